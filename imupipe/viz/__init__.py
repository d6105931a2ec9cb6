"""rerun logging: entity paths (``paths``), ``log_<artifact>`` functions, the default blueprint, the viewer."""
