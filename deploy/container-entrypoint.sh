#!/bin/sh
# The image's entrypoint: mecanumd with the flags given to `run`, listening on
# all of the container's interfaces (a published port is useless otherwise).
# A --bind in the flags wins, since the last --bind counts.
#
# The token comes from the environment, read by mecanumd itself: MECANUMD_TOKEN,
# else MECANUMD_TOKEN_FILE naming a file that holds it (a mounted secret, e.g.
# /run/secrets/mecanumd_token). Without one, mecanumd refuses 0.0.0.0 and says how.
exec /usr/local/bin/mecanumd --bind 0.0.0.0 "$@"
