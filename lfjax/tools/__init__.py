"""Tools behind the scripts: what each `scripts/<name>.py` runs (the script parses its flags, calls, prints)."""
