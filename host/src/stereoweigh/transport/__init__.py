"""Ways to talk to a box: Modbus (this package), the service port (later)."""
