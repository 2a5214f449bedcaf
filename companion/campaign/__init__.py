"""Verification campaigns at scale (issue 15): a campaign file, its generated scenario files, runs on a process
pool or a Dask cluster into one SQLite store (resumable), and the campaign report."""
