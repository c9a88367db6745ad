"""The live twin beside the real lab: ``twin shadow`` (``docs/shadow.md``)."""
