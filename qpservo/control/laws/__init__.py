"""The control laws `Controller` runs, one per `ControlMode`, behind one protocol.

* `law.py`: `ControlLaw.command(frame) -> LawResult`, the frame a law is given and what it returns;
* `qp.py`: the constrained QP (stereo IBVS under every limit), the default;
* `pinv.py`: the paper's law (Eq. 8), `v = -(alpha / dt) J^# e` with a damped least-squares `J^#`, no image limits;
* `pbvs.py`: triangulate the target once, servo the model's TCP there under the same limits;
* `image_servo.py`: what the image-based laws share (progress in the image, the image task);
* `limited_ik.py`: what the QP-based laws share (the QP compiled with its limits, active limits);
* `mink_reference.py`: that QP as mink states it, the reference the compiled one is held to.
"""
