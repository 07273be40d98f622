"""Hardware side of the topic contract: the interface a driver wraps, and an example driver."""
