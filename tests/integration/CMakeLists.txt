# Integration tests run the real executables the way a user would.
