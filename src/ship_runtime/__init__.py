"""ship_runtime: the life of a node process, above the contract: bringup's gate, spinning, shutting down, the CPU meter.

Every node runs through :func:`ship_runtime.process.run_node`, the plant and the controllers through its one
``main()`` (:func:`ship_runtime.process.node_main`; the recorder opens and closes its log around it); the contract
(:mod:`ship_msgs`) stays below it and knows nothing of processes.
"""
