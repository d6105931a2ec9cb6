"""The imupipe command line: parses arguments and config, calls the library, holds no science."""
