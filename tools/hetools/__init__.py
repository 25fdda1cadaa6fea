"""handeye tools: the CLI behind tools/handeye (supervisor, requests, spy, logs, plots, tables)."""
