"""Experiments: fresh-process measurements, the Table 1 harness, campaigns on Dask."""
