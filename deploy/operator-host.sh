#!/usr/bin/env sh
# Operator host: its router joins both; the web page (token-protected off loopback) and the CLI.
set -eu
export QPSERVO_SECURE=${QPSERVO_SECURE:-$HOME/qpservo-secure}
CAMS=${CAMS:-cams.lan}
CTL=${CTL:-ctl.lan}
qpservo router --listen tls/127.0.0.1:7447 --connect "tls/$CAMS:7447" --connect "tls/$CTL:7447" &
sleep 1
qpservo ui --name panda-a --port 8080 --connect tls/127.0.0.1:7447 &
qpservo status --name panda-a --follow --connect tls/127.0.0.1:7447
