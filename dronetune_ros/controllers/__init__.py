"""Controller families besides the paper's Luukkonen law (``model/kernel.control``): ``px4``, PX4's
multicopter cascade."""
