"""What the API does, apart from HTTP: each module takes sessions and plain values and raises server.errors."""
