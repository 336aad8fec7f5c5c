import sys

if __name__ == "__main__":  # worker processes of --jobs must not re-run the command
    try:
        from .cli import main
    except KeyboardInterrupt:  # a Ctrl-C before the command line's own handlers are in place
        print("ebcage: interrupted; no result written", file=sys.stderr)
        sys.exit(130)
    sys.exit(main())
