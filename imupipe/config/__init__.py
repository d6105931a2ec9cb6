"""The typed run configuration: schema, loading with overrides, the generated template."""

from imupipe.config.load import config_hash, load_config, section_hash, to_plain, to_toml, validate
from imupipe.config.schema import Config
from imupipe.config.template import config_template

__all__ = [
    "Config",
    "config_hash",
    "config_template",
    "load_config",
    "section_hash",
    "to_plain",
    "to_toml",
    "validate",
]
