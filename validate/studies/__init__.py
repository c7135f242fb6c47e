"""Studies that chose the engines' settings: timestep and integrator, frictional contact, Drake's approximations."""
