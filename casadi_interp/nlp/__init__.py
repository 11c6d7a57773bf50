"""The NLP, stated once: its structure (:mod:`.spec`), its rules (:mod:`.rules`: bounds,
margins, scales, quadrature), its parameter vector (:mod:`.layout`), its expressions in the
controls (:mod:`.transcription`) and its symbolic form for every task (:mod:`.problem`), with
the numeric goal loss (:mod:`.goal_loss`) and the Gauss–Newton Hessian (:mod:`.hessian`), from
which every engine is lowered."""
