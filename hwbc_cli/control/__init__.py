"""The controller: parameters, CoM-coordinate dynamics, tasks, hierarchy, variants, wrench QP."""
