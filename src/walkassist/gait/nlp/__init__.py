"""The transcription of a gait problem into an NLP solved by IPOPT (CasADi): the half-cycle
collocation problem (:mod:`.collocation`), its cost terms (:mod:`.terms`), its actuation
(:mod:`.actuation`), the exact Hessian (:mod:`.lifted`), several speeds coupled by shared design
variables (:mod:`.coupled`), the second-order check (:mod:`.optimality`) and the cache of built
NLPs (:mod:`.cache`)."""
