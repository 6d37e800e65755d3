"""hdz batch: parameter studies of hdz runs as one command (scripts/hdz_batch.py is the program)."""
