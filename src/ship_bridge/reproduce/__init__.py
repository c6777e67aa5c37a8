"""The papers' experiments run our way: ``scripts/reproduce.py {autopilot,plant,roll,fidelity,bridge,track}``."""
