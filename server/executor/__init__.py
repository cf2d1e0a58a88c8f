"""Moving work: worker processes that train runs, and the supervisor that records what they report.

Design notes section 5: the server process is the only writer of the database; a run is the unit of work; the
local backend trains one run at a time per worker process (a kill -9 takes down that run only, never a pool),
each forked from a warm forkserver or spawned (learners/running/worker_start.py), and events flow back over one pipe
per worker.
"""
