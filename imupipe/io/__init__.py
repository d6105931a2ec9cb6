"""Reading and writing files: Xsens exports, synchronised streams, result files. The only layer that does I/O."""
