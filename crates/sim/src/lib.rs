//! Simulation of a six-wheeled skid-steer robot driving a planned path (rapier3d).
