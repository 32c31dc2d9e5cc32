# Service tests start a real server on port 0 and talk to it through real stubs.
