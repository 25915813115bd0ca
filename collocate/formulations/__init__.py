"""Formulations: a problem resolved against its model and trial and turned into an NLP, solved, and written out.
Today the direct collocation of paper 004 (:mod:`.collocation`, with its transcription and schemes); what a
formulation must provide is in docs/architecture.md."""
