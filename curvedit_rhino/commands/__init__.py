"""Commands: the code the command line, the batch runner and the Rhino button share."""
