#!/usr/bin/env sh
# Control host: its router joins the camera host's; one service per robot.
set -eu
export QPSERVO_SECURE=${QPSERVO_SECURE:-$HOME/qpservo-secure}
CAMS=${CAMS:-cams.lan}
qpservo router --listen tls/127.0.0.1:7447 --listen tls/0.0.0.0:7447 --connect "tls/$CAMS:7447" &
sleep 1
qpservo serve --robot panda --name panda-a --connect tls/127.0.0.1:7447 &
qpservo serve --robot panda --name panda-b --connect tls/127.0.0.1:7447 &
wait
