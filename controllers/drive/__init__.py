"""The drive (thesis §2.7, §4.1.1): wheel speeds to PWM duty through the inverse motor map (``low_level``,
eqs. 2.5–2.6 and 4.1–4.6), the caster's drag (``caster``) and open-loop duty programs (``openloop``)."""
