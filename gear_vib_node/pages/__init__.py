"""Pages generated from the code: msgs_doc/README.md from the topic contract, the
parameter reference, and the marked parts of docs/ that commands write into."""
