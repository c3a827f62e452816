"""What an aggregate does in a fluid: shape descriptors and terminal settling velocity.

* :mod:`~scarlet.settling.descriptors` — L ≥ I ≥ S, elongation, flatness, d_eq, areas,
  sphericity and mean projected area of a body;
* :mod:`~scarlet.settling.ellipsoid` — their closed forms for an ellipsoid;
* :mod:`~scarlet.settling.fluid` — air at a temperature and pressure, and the liquids of
  settling columns (water, glycerol, silicone oils);
* :mod:`~scarlet.settling.drag` — the drag laws (Bagheri & Bonadonna 2016, the default;
  Ganser 1993; the standard drag curve of the volume-equivalent sphere);
* :mod:`~scarlet.settling.terminal` — the terminal velocity from the force balance;
* :mod:`~scarlet.settling.options` — the ``[settling]`` config table;
* :mod:`~scarlet.settling.aggregate` — an aggregate's and its print's settling;
* :mod:`~scarlet.settling.observed` — the velocity an observed size and density imply.

The command ``scarlet settle`` is :mod:`scarlet.cli.settle`.
"""
