"""``python -m imupipe_cli`` = ``imupipe``."""

from imupipe_cli.main import entry

if __name__ == "__main__":
    entry()
