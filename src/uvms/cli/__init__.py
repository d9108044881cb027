"""Command-line interface: ``uvms model``, ``uvms run``, ``uvms compare``, ``uvms campaign``."""
