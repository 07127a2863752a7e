"""The clce-fem command line: subcommands, shared options, run.toml configuration, sweeps and
progress lines."""
