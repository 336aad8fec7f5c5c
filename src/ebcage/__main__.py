import sys

from .cli import main

if __name__ == "__main__":  # worker processes of --jobs must not re-run the command
    sys.exit(main())
