# Examples are compiled in-tree and, by a test, against the installed package.
