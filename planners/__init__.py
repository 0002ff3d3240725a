"""Planning: the STL language (:mod:`planners.stl`) and the STL planner."""
