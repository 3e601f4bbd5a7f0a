"""Generated from firmware/app/modbus/register_map.json by tools/gen/modbus_map.py; do not edit."""

MAP_VERSION = 6
INPUT_REGISTERS = 76
HOLDING_REGISTERS = 3

# name: (address, type, words)
INPUT = {
    'vendor': (0, 'string', 8),
    'model': (8, 'string', 8),
    'fw_major': (16, 'u16', 1),
    'fw_minor': (17, 'u16', 1),
    'fw_patch': (18, 'u16', 1),
    'map_version': (19, 'u16', 1),
    'param_generation': (20, 'u32', 2),
    'param_checksum': (22, 'u32', 2),
    'test_float': (24, 'f32', 2),
    'seq': (26, 'u32', 2),
    'capture_time_ms': (28, 'u64', 4),
    'volume_m3': (32, 'f32', 2),
    'mass_kg': (34, 'f32', 2),
    'level_m': (36, 'f32', 2),
    'quality': (38, 'f32', 2),
    'status': (40, 'u16', 1),
    'fault_code': (41, 'u16', 1),
    'seq_end': (42, 'u32', 2),
    'count_camera_timeout': (44, 'u32', 2),
    'count_sync_skew': (46, 'u32', 2),
    'count_dark_frame': (48, 'u32', 2),
    'count_frozen_frame': (50, 'u32', 2),
    'count_measure_failed': (52, 'u32', 2),
    'material_index': (54, 'u16', 1),
    'measurements_total': (55, 'u32', 2),
    'audit_counter': (57, 'u32', 2),
    'volume_u_m3': (59, 'f32', 2),
    'mass_u_kg': (61, 'f32', 2),
    'inconsistency': (63, 'u16', 1),
    'count_inconsistent': (64, 'u32', 2),
    'sharpness': (66, 'f32', 2),
    'saturated_fraction': (68, 'f32', 2),
    'dark_fraction': (70, 'f32', 2),
    'soc_temp_c': (72, 'f32', 2),
    'throttled': (74, 'u32', 2),
}
HOLDING = {
    'command': (0, 'u16', 1),
    'material': (1, 'u16', 1),
    'density_kg_m3': (2, 'u16', 1),
}
STATUS_BITS = {
    'measuring': 0,
    'valid': 1,
    'fault': 2,
    'camera_timeout': 3,
    'sync_skew': 4,
    'dark_frame': 5,
    'frozen_frame': 6,
    'low_quality': 7,
    'tare_missing': 8,
    'sealed': 9,
    'params_trial': 10,
    'inconsistent': 11,
    'audit_trail_broken': 12,
    'window_dirty': 13,
    'clock_unsynced': 14,
}
FAULTS = {
    0: 'none',
    1: 'camera_timeout',
    2: 'sync_skew',
    3: 'dark_frame',
    4: 'frozen_frame',
    5: 'measure_refused',
    6: 'tare_missing',
    7: 'inconsistent',
    8: 'zero_out_of_range',
}
INCONSISTENCY_BITS = {
    'unmeasured_contact': 0,
    'prism_disagrees': 1,
    'floor_offset': 2,
    'no_empty_floor': 3,
    'below_reference': 4,
    'noisy': 5,
    'camera_height': 6,
    'unmeasured_changed': 7,
}
COMMANDS = {'trigger': 1, 'take_tare': 2, 'clear_faults': 3}
TEST_FLOAT = 123456.0
