"""The `improper-ros` subcommands: each module's register(subparsers) adds its parser."""
