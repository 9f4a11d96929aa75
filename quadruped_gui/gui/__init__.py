"""The window: a document (display-free) and the panels around it."""
