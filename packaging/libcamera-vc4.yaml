# stereoweigh: the Raspberry Pi pipeline handler's configuration for the
# Raspberry Pi 4 and Compute Module 4 (VC4): point LIBCAMERA_RPI_CONFIG_FILE
# at it in a drop-in of stereoweighd.service (the unit names the Pi 5's).
# The cameras are triggered externally (imx296 trigger_mode=1): between two
# frames the sensor is silent for a whole measuring period, up to
# schedule.period_s's maximum of 86400 s. The handler's default timeout
# (max(1 s, 5 frame lengths)) would fire between frames, stop streaming and
# cancel every request; this one is longer than the longest period (25 h).
# The daemon's own wait (capture.timeout_ms) judges each triggered frame.
{
    "version": 1.0,
    "target": "bcm2835",
    "pipeline_handler":
    {
        "camera_timeout_value_ms": 90000000
    }
}
