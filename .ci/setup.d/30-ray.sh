# Ray for the Ray executor's tests (tests/scale/test_ray.py): `make test` installs the `ray` extra, and the tests
# start their own Ray on this machine. With EVONAV_REQUIRE_RAY=1 a missing Ray fails them instead of skipping.
export EXTRAS="${EXTRAS:-test},ray"
export EVONAV_REQUIRE_RAY=1
