"""Programs: the command line (simulate, sweep, bench, reproduce) and the web app."""
