"""Tools behind the scripts: what each `scripts/<name>.py` runs (the script parses its flags, calls, prints;
`export_policy` and `figures` hold their flags too, as `lfjax export` and `lfjax figures` run them)."""
