#!/bin/sh
# Runs the demo's reader/TF/PNG unit test (tests/demo/test_demo_io.c):
# fixtures, shared datasets across formats, bad inputs, PNG round trip.
B=${B:-build}
exec "$B/demo/test_demo_io"
