"""The experiments of the paper: protocol, tables, runner, claims and plots."""
