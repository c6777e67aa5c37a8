"""Campaigns: YAML grids of cases run on Dask with a fast ROS-free engine or the node graph, to a Parquet table and polars."""
