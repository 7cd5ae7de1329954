"""The gait problems: prediction (:mod:`.predict`, one solve; :mod:`.multistart`, the starts and
the optimum kept; :mod:`.starts`, how a start is made), tracking (:mod:`.track`) and the co-design
of gait and device (:mod:`.codesign`), with prediction's settings (:mod:`.settings`)."""
