# rotkit::average — filled in by its issue.
