"""Synthetic scenes and stereo pairs with exactly known truth."""
