#!/usr/bin/env sh
# Camera host: the router every other host joins, and the robots' cameras (a sim here; on real
# hardware `qpservo camera --device 0 2 --info cams.yaml --name panda-a`).
set -eu
export QPSERVO_SECURE=${QPSERVO_SECURE:-$HOME/qpservo-secure}
qpservo router --listen tls/127.0.0.1:7447 --listen tls/0.0.0.0:7447 &
sleep 1
qpservo sim panda --name panda-a --connect tls/127.0.0.1:7447 &
qpservo sim panda --name panda-b --connect tls/127.0.0.1:7447 &
wait
