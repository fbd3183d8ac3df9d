# rotkit::estimate — filled in by its issue.
