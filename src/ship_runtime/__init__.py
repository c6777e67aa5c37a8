"""ship_runtime: the life of a node process, above the contract: bringup's gate, spinning, shutting down, the CPU meter.

Every node (the plant, the controllers, the recorder) runs through :func:`ship_runtime.process.node_main`; the
contract (:mod:`ship_msgs`) stays below it and knows nothing of processes.
"""
