"""Off-screen video from a run's logs: the GL back end (``gl``), the logged states replayed into the scene
(``replay``), the cameras (``cameras``), the overlay of paths, trails and captions (``overlay``), the
encoder (``encoding``) and the whole film (``render``). ``onboard_camera`` renders the UAVs' camera images
during a run: a sensor of the fire mission, here because it is this renderer."""
