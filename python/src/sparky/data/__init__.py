"""Package data: sparky.params and sparky.dbc, copied from data/ at build time."""
