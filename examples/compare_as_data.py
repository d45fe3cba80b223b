"""compare-models from Python: the tables as data, files only if you ask for them."""

import cosim
from cosim.studies.report import status_words

if __name__ == "__main__":
    c = cosim.compare_models(["lqr-step", "plate-step"], models=["full", "reduced", "linear"])
    for scenario, block in c.scenarios.items():
        print(f"{scenario} (reference {block['reference']}):")
        for model, row in block["models"].items():
            # deviations count while the reference's contact assumption holds
            print(f"  {model:<8} max deviation {row['max_dev_m']:.2e} m  "
                  f"[{status_words(row)}]")
    # c.write("results/compare-models") writes report.md, summary.json and the plots
