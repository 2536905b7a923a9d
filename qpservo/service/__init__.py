"""The servo service (`qpservo serve`), one concept per module.

`core`: `ServoCore`, the service as pure state (inputs and clocks in, what to publish
out), with `events` (its inputs and outputs), `reporting` (the status), `staleness`,
`observing` and `following` (perception and the followed targets); `pairing`: which
stereo pair to serve; `inbox` and `node`: the Zenoh node around the core.
"""
