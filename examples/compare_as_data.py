"""compare-models from Python: the tables as data, files only if you ask for them."""

import cosim

if __name__ == "__main__":
    c = cosim.compare_models(["lqr-step", "plate-step"], models=["full", "reduced", "linear"])
    for scenario, block in c.scenarios.items():
        print(f"{scenario} (reference {block['reference']}):")
        for model, row in block["models"].items():
            print(f"  {model:<8} max deviation {row['max_dev_m']:.2e} m  [{row['status']}]")
    # c.write("results/compare-models") writes report.md, summary.json and the plots
