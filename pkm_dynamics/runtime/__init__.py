"""Runtime: the immutable Model, its Data workspace and the algorithms on them (inverse and forward
dynamics, M/c/g, regressor, simulation). Imports neither SymPy, the generator nor rclpy."""
