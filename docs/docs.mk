# docs/: the figures of docs/model.md, drawn from the library.
.PHONY: docs-figures
docs-figures: $(SPARKY_A)
	./docs/figures/make-figures.sh
