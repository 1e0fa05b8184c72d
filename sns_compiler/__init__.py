"""sns-compiler: declarative synthetic nervous systems."""
