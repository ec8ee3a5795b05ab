"""Study the model: simulation (guardrails, the C and Python engines), trajectories, forces,
closed-loop control, motion planning, inverse kinematics and reaching a point."""
