"""PX4's multicopter cascade as a controller family: its parameters, its law in the kernel, its episodes."""
