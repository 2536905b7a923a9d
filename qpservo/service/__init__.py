"""The servo service (`qpservo serve`): the Zenoh node around the controller."""
