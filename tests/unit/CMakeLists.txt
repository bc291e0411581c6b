# unit tests: filled in by tests/unit
