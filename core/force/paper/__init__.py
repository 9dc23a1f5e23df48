"""The paper's force laws, as the paper writes them: basic impedance (:mod:`.basic`), AIC
(:mod:`.aic`), AVIC (:mod:`.avic`), their shared Python side (:mod:`.common`) and their readable
twin (:mod:`.twin`, needs torch).  Each law file registers its law in :mod:`core.force.registry`."""
