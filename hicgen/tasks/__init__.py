"""Experiments over a Plant: phases as data, guards, runner, typed run log, gates from ground truth,
the drag_to_edge and wipe tasks, demo, the seed's scenarios and plots (docs/architecture.md)."""
