"""imupipe: Xsens IMU recordings of sit-to-stand to a simulated, exportable exoskeleton controller."""

__version__ = "0.7.0"
