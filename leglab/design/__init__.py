"""The design search over the planner's free parameters: its space, search, Table III in consistent physics, report, command."""
