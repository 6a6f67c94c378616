"""The main window, its menus and layout, the parts that act for it, and the unattended self-test."""
