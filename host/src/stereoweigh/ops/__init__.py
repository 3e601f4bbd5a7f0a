"""Operations on a box, as plain functions taking the box first."""
