"""The robot side: sensors, arm, MC-dropout model, acquisition strategies, trial loop."""
