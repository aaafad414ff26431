"""Imported by the solver processes' forkserver (:data:`service.solver_pool.PRELOAD`): loads the
compiled kernels once there, so that every solver process forked from it starts with them loaded."""

from allocator.solvers import warm_up

warm_up()
